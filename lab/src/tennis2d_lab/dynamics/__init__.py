"""Dynamics models of the flying ball (thesis chapter 6): datasets, models, predictors."""
