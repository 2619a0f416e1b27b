"""Work spread over processes or machines with dask.distributed, above the applications it runs.

``engine`` (:class:`~.engine.Engine`: a local cluster of processes, or the user's Dask cluster by its
address; the ordered map the diagnosis' candidate fits run through) and ``dataset`` (many recordings
replayed at once, one task each: the task list, the outputs' names, the skip-if-complete rule, the
results a summary is written from). Nothing here computes: every task calls the single command's own
function.
"""

from .dataset import (DatasetProgress, RecordingResult, RecordingTask, ReplayJob, Status, find_recordings, plan_dataset,
                      replay_dataset, replay_recording)
from .engine import Engine, check_jobs, check_scheduler, default_jobs

__all__ = ["Engine", "default_jobs", "check_jobs", "check_scheduler", "DatasetProgress", "RecordingResult",
           "RecordingTask", "ReplayJob", "Status", "find_recordings", "plan_dataset", "replay_dataset",
           "replay_recording"]
