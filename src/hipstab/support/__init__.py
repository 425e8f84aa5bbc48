"""Infrastructure every layer may use: errors, progress display, output directories, forked calls, dask scale-out."""
