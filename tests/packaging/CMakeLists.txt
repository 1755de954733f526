# Packaging tests: filled in below.
