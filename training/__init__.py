"""Expert data collection (``letsdrive collect``, :mod:`training.collect`) and datasets
(:mod:`training.dataset`); network training and checkpoint export come next."""
