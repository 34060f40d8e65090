"""Expert data collection, datasets, network training and checkpoint export (coming with the
history-image and expert issues)."""
