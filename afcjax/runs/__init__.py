"""Running a sweep: chunks of scenarios computed locally or as Dask tasks, the resumable chunk
folder, the dry run, and the results tables, summaries and maps reduced from the chunks."""
