# firmware/: levelscan-fw, the onboard program.
