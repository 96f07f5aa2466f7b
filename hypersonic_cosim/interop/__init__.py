"""Running our FMUs and .ssp in other FMI tools, and comparing with our master."""
