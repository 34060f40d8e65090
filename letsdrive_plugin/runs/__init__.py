"""Batch runs, shared by evaluation and training: the job of one drive and the resumable loop
over many (:mod:`.jobs`), where the jobs run (:mod:`.executors`), the append-only run logs
(:mod:`.records`) and the command-line options every batch command shares (:mod:`.options`)."""
