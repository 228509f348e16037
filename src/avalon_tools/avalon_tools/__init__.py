"""Launcher and the avalon CLI: launch, run, topic, bag, plot, dashboard, bench."""
