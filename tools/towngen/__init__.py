"""The parts of the sample town that ``tools/make_town.py`` writes (see its docstring)."""
