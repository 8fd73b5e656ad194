"""Figures of the Siciliano & Villani 2000 scenarios."""
