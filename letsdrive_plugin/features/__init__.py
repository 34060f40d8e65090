"""What the networks see: the history images H and I (:mod:`.raster`), drawn for the
simulator's history and, batched, for search nodes."""
