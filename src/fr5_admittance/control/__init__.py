"""control sub-package."""
