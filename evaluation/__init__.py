"""Batch evaluation: resumable runs over map sets, the paper's metrics, tables and reports."""
