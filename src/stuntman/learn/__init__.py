"""Measuring controllers: perturbed episodes (paper 4.2.2), evaluation, features for learned pre-conditions."""
