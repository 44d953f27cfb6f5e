"""Experiments layer: the benchmark runner, the speed bench and the main job. They own
isolation, timing and the run folder."""
