"""Task sequences of virtual fixtures (seed slides 63-66): phases with their own constraint sets,
switched when a phase's condition holds (`sequence`); the suture's phases (`suture`); the
session's `task` section (`config`)."""
