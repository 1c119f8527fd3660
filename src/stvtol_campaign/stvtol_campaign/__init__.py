"""Monte Carlo campaigns over the stvtol batch cores (issue 9; docs/design.md §2, §9, §10)."""
