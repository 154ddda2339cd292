"""Matplotlib figures (imported lazily by the CLI; the Agg backend is used)."""
