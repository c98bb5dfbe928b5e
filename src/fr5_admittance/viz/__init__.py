"""viz sub-package."""
