"""The node's messages: topics, types and CDR bytes, TF frames, markers, the URDF and the Jazzy typestore."""
