"""The commands that are not DVC stages: `repro` (runs the stages), `bench`, `ablate`, `profile`, `readme`, `view`."""
