# One folder per plugin, each its own target.
