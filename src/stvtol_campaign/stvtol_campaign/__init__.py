"""Monte Carlo campaigns over the stvtol batch cores (issue 9; DESIGN.md §2, §9, §10)."""
