"""Where a scene goes: a meshcat server child process (:mod:`.server`, its entry point
``_meshcat_server.py``), an in-process recorder for offline scenes (:mod:`.recorder`), the
self-contained static page and the commands in it (:mod:`.static_html`), and PNG pictures
from headless Chromium (:mod:`.png`)."""
