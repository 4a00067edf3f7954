# daemon/: see README.md; no targets yet.
