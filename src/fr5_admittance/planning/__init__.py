"""planning sub-package."""
