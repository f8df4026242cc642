"""The job system: worker threads, jobs with dependencies, fork/join with ``parallel_for``; waiting threads help."""

from loligo.jobs.scheduler import Job, JobError, JobSystem

__all__ = ["Job", "JobError", "JobSystem"]
