"""Planner invocation, plan model, validation and the online executive."""
