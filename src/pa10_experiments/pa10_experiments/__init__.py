"""The pa10 command: experiments, MCAP bags, analysis, campaigns."""
