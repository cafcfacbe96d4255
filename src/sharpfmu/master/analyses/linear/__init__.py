"""Linear stability about trimmed, deformed states (Sec. IV.C): the coupled discrete-time system,
its eigenvalues, flutter searches."""
