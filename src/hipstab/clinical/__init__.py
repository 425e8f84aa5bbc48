"""Clinical read-out: published DEXA cohorts (per-cent BMD change per Gruen zone) and the
calibration of calendar time against them (docs/clinical.md)."""
