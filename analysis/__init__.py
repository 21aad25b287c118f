"""Analysis: read the engine's output and rebuild every observable of docs/model.md."""
