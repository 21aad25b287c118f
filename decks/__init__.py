"""Decks: parameters → rendered engine input + initial data, and the engine runner."""
