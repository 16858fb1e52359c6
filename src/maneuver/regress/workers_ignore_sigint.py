"""Imported by the local workers' fork server only (the first of its preload modules, fork_server.py):
Ctrl-C is ignored in it and in every worker it forks until the worker installs its own stop handler
(worker.install_stop_handler, in its first call).

The fork server restores, in each worker it forks, the SIGINT disposition it found after its preload
(multiprocessing.forkserver.main). Without this that is Python's default, and a Ctrl-C that reaches
the process group while a worker is still starting killed it with a traceback, so its run was
retried or reported as an error instead of stopped like the others.
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
