"""Experiments layer: closed-loop runs of Sect. VII-VIII on the KUKA LWR IV and Table I."""
