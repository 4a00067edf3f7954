# io/: see README.md; no targets yet.
