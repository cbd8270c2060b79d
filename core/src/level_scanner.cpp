// Filled in by the core engine commit.
