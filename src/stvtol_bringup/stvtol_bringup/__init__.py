"""Bring-up of the stvtol graph: bag recorder, bag player and bag tools (docs/design.md §9)."""
