"""Accuracy metrics: the relations metric, ATE/RPE, and map accuracy against true geometry."""
