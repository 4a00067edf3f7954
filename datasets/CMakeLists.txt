# datasets/: see README.md; no targets yet.
