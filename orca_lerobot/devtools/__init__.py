"""Tools that check the code itself (not used at run time)."""
