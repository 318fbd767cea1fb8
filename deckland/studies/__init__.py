"""Studies of the simulator and the classic pipeline, and the landing demo: the commands
that measure one thing and draw it (``deckland demo``, ``fly``, ``marker-study``, ``render``,
``pad-visibility``, ``bench-speed``)."""
