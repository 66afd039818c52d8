"""Phone timings from audio, or from word-level timings: the `align` stage (after timings and tts).

    result = align_audio("actor.wav", "Hello there.", "en")        # forced alignment
    result = align_word_file("reply.json", "en", audio=None)        # ElevenLabs / Whisper / CSV words
    result.phones  # [Segment] in the parameter set's labels;  result.words  # [(start, end, word)]

audio.py decodes any recording; frontend.py gives each word's phones (the TTS front end);
sphinx.py aligns English audio (pocketsphinx); refine.py moves boundaries onto the spectral
change near them; wordfiles.py reads word and character timing files; spread.py lays a word's
phones over its span; output.py writes TextGrid, xlabel and CSV. synthesis.py (alignment against
the project's own synthesis of the text) aligns the other languages.
"""

from animatronic.align.core import Alignment, align_audio, align_word_file, recognize_audio

__all__ = ["Alignment", "align_audio", "align_word_file", "recognize_audio"]
