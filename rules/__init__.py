"""Activity rules (YAML): attributes, thresholds, activities, plans."""
