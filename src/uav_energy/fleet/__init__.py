"""A fleet's logs: one row per flight (batch), each pack's health, and the trends (fleet)."""
