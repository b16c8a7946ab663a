//! The colours emotions are drawn in (the studio's wheel and mood chart, `adverb history`'s
//! chart), in one place: a rules file's own `colour`, else the colour of Plutchik's wheel for an
//! emotion whose name or one of whose regions is one of his eight basic emotions (so `happiness`
//! with regions serenity, joy, ecstasy is yellow), else a colour of its own from a ring of
//! others. No emotion is drawn grey.

/// Plutchik's eight basic emotions (with the names the bundled rules use for two of them) and
/// their colours on his wheel, in wheel order.
pub const PLUTCHIK: [(&[&str], &str); 8] = [
    (&["joy"], "#f9d423"),
    (&["trust", "acceptance"], "#8bc34a"),
    (&["fear"], "#2e7d32"),
    (&["surprise"], "#26a69a"),
    (&["sadness"], "#1e88e5"),
    (&["disgust", "loathing"], "#8e44ad"),
    (&["anger"], "#e53935"),
    (&["anticipation", "curiosity"], "#fb8c00"),
];

/// Colours for emotions that are none of Plutchik's, distinct from his and from each other.
const OTHERS: [&str; 8] = [
    "#d81b60", "#5e35b1", "#00897b", "#c0ca33", "#6d4c41", "#3949ab", "#f4511e", "#00acc1",
];

/// The colour of an emotion called `name` with `regions`, the `index`-th its rules declare.
pub fn default_colour(name: &str, regions: &[String], index: usize) -> &'static str {
    let names = std::iter::once(name).chain(regions.iter().map(String::as_str));
    for n in names {
        if let Some((_, colour)) = PLUTCHIK.iter().find(|(known, _)| known.contains(&n)) {
            return colour;
        }
    }
    OTHERS[index % OTHERS.len()]
}

/// Whether `text` is a colour as the rules write it: `#rrggbb`.
pub fn is_colour(text: &str) -> bool {
    text.len() == 7 && text.starts_with('#') && text[1..].chars().all(|c| c.is_ascii_hexdigit())
}

/// The red, green and blue of a `#rrggbb` colour (black for anything else).
pub fn rgb(colour: &str) -> (u8, u8, u8) {
    let channel = |i: usize| {
        colour
            .get(i..i + 2)
            .and_then(|h| u8::from_str_radix(h, 16).ok())
            .unwrap_or(0)
    };
    if is_colour(colour) {
        (channel(1), channel(3), channel(5))
    } else {
        (0, 0, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_renamed_emotion_keeps_its_colour_by_its_regions_and_a_new_one_gets_its_own() {
        let joy = default_colour("joy", &[], 0);
        let regions = ["serenity".to_string(), "joy".into(), "ecstasy".into()];
        assert_eq!(default_colour("happiness", &regions, 5), joy);
        let new = default_colour("boredom", &["ennui".into()], 0);
        assert!(is_colour(new));
        assert!(PLUTCHIK.iter().all(|(_, c)| *c != new));
        assert_ne!(default_colour("a", &[], 0), default_colour("b", &[], 1));
        assert_eq!(rgb("#f9d423"), (0xf9, 0xd4, 0x23));
        assert!(!is_colour("grey") && !is_colour("#12345g"));
    }
}
