# the Python module (filled in below)
