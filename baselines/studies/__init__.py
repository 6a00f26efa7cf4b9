"""Studies: experiments built on the baselines that the single-paper reproductions could not run.

* :mod:`baselines.studies.generalisation`: do seed 003's evolved drivers drive on tracks they
  have never seen?
"""
