"""What a feedback run writes and prints: summary.json, plots, VTU, the end-of-run summary, reports."""
