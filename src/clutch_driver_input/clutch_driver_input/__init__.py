"""Pedal and clamp-load profiles of dry-clutch engagements and the profile player node."""
