"""Phone timings from audio, or from word-level timings: the `align` stage (after timings and tts).

audio.py decodes any recording; the aligners turn audio + text, or a word/character timing file
(ElevenLabs, Whisper, CSV), into phone segments labelled with the parameter set's phones.
"""
