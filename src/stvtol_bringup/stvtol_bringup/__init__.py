"""Bring-up of the stvtol graph: bag recorder, bag player and bag tools (DESIGN.md §9)."""
