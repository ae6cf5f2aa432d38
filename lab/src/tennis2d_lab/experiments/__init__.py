"""Experiments as data: table specs, a resumable runner, reports."""
