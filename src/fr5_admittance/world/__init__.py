"""world sub-package."""
