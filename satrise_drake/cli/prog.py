"""The command's name, for its messages (a module of its own: the start-up imports nothing
else before the signal handlers are installed)."""

PROG = "satrise-drake"
