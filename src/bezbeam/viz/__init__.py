"""Pictures and progress: off-screen PyVista rendering (:mod:`.render`, lazy), plots
(:mod:`.plots`: the run's pictures drawn by :mod:`.chart` with Pillow, the others with
matplotlib), the progress bar (:mod:`.progress`). Imports io only."""
