"""Reports: results.json, tables and figures of every job, beside the paper's own numbers."""
