"""Reference controllers: pure functions and small state machines, observation in, wheel speeds out."""
