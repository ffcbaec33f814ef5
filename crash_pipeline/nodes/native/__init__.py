"""The node processes' compiled part: the watchdog (``watchdog.c``, used by ``nodes.watchdog``)."""
