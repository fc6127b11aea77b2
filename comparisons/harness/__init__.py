"""The validation harness: per-speed validation, sweeps, mutations, beam check, findings, verdicts, the validate job."""
