"""Scenes as data plus one init function (pyro2 style); the solver imports none of them."""
