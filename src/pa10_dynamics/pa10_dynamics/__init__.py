"""Rigid-body dynamics of the Mitsubishi PA10-6CE on a fixed or moving base (Wronka 2010), on Pinocchio."""
