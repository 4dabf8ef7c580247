"""`pilotwave stability` (placeholder, replaced by the stability module's author)."""
