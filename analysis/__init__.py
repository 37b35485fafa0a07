"""Statistics half of the quinoa DEM calibration study (never imports yade)."""
