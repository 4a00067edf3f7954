# dnf/: see README.md; no targets yet.
