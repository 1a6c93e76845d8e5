"""Auto-grading: the check engine (checks), the submission protocol, and isolated runs."""
