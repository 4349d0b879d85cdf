"""File-format plumbing shared by the readers and writers of tbi's input and output files."""
