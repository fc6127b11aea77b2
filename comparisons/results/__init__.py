"""Result I/O: the results schema, JSON writing, harness defaults and input limits."""
