//! The input normaliser and the matcher on arbitrary user input, against a bot that uses
//! wildcards, srai, that, topic, conditions and the person swaps. `cargo fuzz run aiml_input -s
//! none` (from engine/).
#![no_main]

use std::path::Path;
use std::sync::Mutex;

use adverb_dialogue::{Bot, Session};
use libfuzzer_sys::fuzz_target;

const AIML: &str = r#"<aiml version="1.0.1">
<category><pattern>HELLO</pattern><template>Hi! What is your name?</template></category>
<category><pattern>*</pattern><that>WHAT IS YOUR NAME</that>
  <template><think><set name="name"><star/></set></think>Hello <get name="name"/>.</template></category>
<category><pattern>_ ROBOT *</pattern><template><srai><star index="2"/></srai> <person><star/></person></template></category>
<category><pattern>I * YOU</pattern><template><person2><star/></person2> <gender><star/></gender></template></category>
<category><pattern>* AGAIN</pattern><template><srai><star/> AGAIN</srai></template></category>
<category><pattern>MOOD *</pattern><template><set name="topic"><star/></set>
  <condition name="name"><li value="*">known</li><li>unknown</li></condition></template></category>
<topic name="*"><category><pattern>*</pattern><template><topicstar/> <thatstar/> <sentence><input/></sentence></template></category></topic>
<category><pattern>*</pattern><template><formal><star/></formal> <uppercase><that/></uppercase></template></category>
</aiml>"#;

static BOT: Mutex<Option<(Bot, Session)>> = Mutex::new(None);

fuzz_target!(|data: &[u8]| {
    let Ok(input) = std::str::from_utf8(data) else {
        return;
    };
    let mut guard = BOT.lock().unwrap();
    let (bot, session) = guard.get_or_insert_with(|| {
        let mut bot = Bot::new(Default::default(), 1);
        let warnings = bot.add_text(AIML, Path::new("fuzz.aiml"));
        assert!(warnings.is_empty(), "{warnings:?}");
        (bot, Session::new("fuzz"))
    });
    let _ = bot.respond(session, input);
    bot.warnings.clear();
});
