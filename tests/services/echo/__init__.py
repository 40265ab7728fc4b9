"""A test service: answers each Utterance with a Reply that repeats it.

It runs on the same service runtime as the real services, so the integration
tests exercise the real bus boundary (decoding, refusal, Error documents,
liveliness) and the supervisor's handling of real processes.  Options make it
crash on start, crash after a while, or ignore SIGTERM.
"""
