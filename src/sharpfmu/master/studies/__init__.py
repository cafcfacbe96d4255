"""One module per study kind of ``[study]``; each exposes ``run(run: Run)`` (see sharpfmu.master.run)."""
