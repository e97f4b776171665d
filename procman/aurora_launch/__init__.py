"""aurora-launch: a single-host stand-in for procman (github.com/ashuang/procman).

One module per concern, so the parser can be tested without running anything:
pmd (the .pmd syntax and its refusals), model (what a file says), exec_words (exec
strings), plan (what a session will start), run_folder, command_run and session (running
it), cli (flags and exit codes).  What is supported and how it behaves: procman/README.md.
"""
