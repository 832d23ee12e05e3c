//! The LLM backend: an OpenAI-compatible chat-completions client (OpenAI, Ollama,
//! llama.cpp server, vLLM). POST `{base_url}/chat/completions` with the system prompt
//! [`SYSTEM_PROMPT`] and a user message holding the current prompt, the motion history
//! and the command; the answer must be one JSON object (a ```json fence is accepted)
//! with `prompt`, `closest_prompt_in_history` and `motion_history`. Answers that do not
//! parse or validate, HTTP errors and timeouts are retried a bounded number of times;
//! then the embedded refiner answers, with a warning, and the refinement's `backend`
//! says so.

use std::sync::Arc;
use std::time::Duration;

use serde_json::{Value, json};

use crate::embedded::EmbeddedRefiner;
use crate::{RefineError, Refinement, Refiner, check_command, history_with};

/// The system prompt (after the paper's refinement prompt).
pub const SYSTEM_PROMPT: &str = r#"You help a humanoid robot learn motions from language. Each motion is learned from a text prompt that a text-to-motion model turns into a human motion. The user gives commands one at a time, to ask for a new motion or to refine the current one. For each command you have two tasks.

Task 1: create or update the prompt for the text-to-motion model so that it incorporates the command. Describe one concrete body motion (or a short sequence joined by "then") in plain words, in the style "a person walks forward slowly" or "a person waves to a friend with the right hand". A command that only modifies ("slow down", "faster", "higher", "use your left hand", "twice", "again") changes the current prompt and keeps the rest of it. "instead" replaces the action and keeps the modifiers; "then ..." appends an action; "stop" means "a person stands still". Turn abstract commands into concrete movements: "celebrate" becomes "a person celebrates by hopping with the arms up", "say hello" becomes "a person waves hello with the right hand".

Task 2: from the motion history (prompts of motions the robot has already learned), choose the prompt closest to the new prompt, whose learned motion will initialize learning of the new one, or null when no prompt in the history is similar enough. Similar means the same kind of movement: walking slowly is similar to walking fast, waving is similar to raising a hand, but jumping is very different from walking. Copy the chosen prompt exactly as it appears in the motion history.

Answer with only one JSON object and no other text, with exactly these keys:
{"prompt": "<the new prompt>", "closest_prompt_in_history": "<a prompt from the motion history>" or null, "motion_history": [<the motion history with the new prompt appended>]}"#;

/// Environment variable: the server's base URL (e.g. `http://localhost:11434/v1`).
pub const BASE_URL_ENV: &str = "WIA_LLM_BASE_URL";
/// Environment variable: the model name.
pub const MODEL_ENV: &str = "WIA_LLM_MODEL";
/// Environment variable: the API key (else `OPENAI_API_KEY`).
pub const API_KEY_ENV: &str = "WIA_LLM_API_KEY";
/// Default base URL (OpenAI).
pub const DEFAULT_BASE_URL: &str = "https://api.openai.com/v1";
/// Default model.
pub const DEFAULT_MODEL: &str = "gpt-4o-mini";

/// Settings of the chat backend.
#[derive(Clone, PartialEq)]
pub struct ChatConfig {
    /// Base URL; requests go to `{base_url}/chat/completions`.
    pub base_url: String,
    /// Model name.
    pub model: String,
    /// Bearer token, if any.
    pub api_key: Option<String>,
    /// Time limit of one request (connect, send, answer).
    pub timeout: Duration,
    /// Retries after a failed attempt (so at most `1 + max_retries` requests).
    pub max_retries: u32,
}

impl std::fmt::Debug for ChatConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChatConfig")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<set>"))
            .field("timeout", &self.timeout)
            .field("max_retries", &self.max_retries)
            .finish()
    }
}

fn env(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.trim().is_empty())
}

impl ChatConfig {
    /// From the arguments where given (non-empty), else the environment
    /// (`WIA_LLM_BASE_URL`, `WIA_LLM_MODEL`, `WIA_LLM_API_KEY` / `OPENAI_API_KEY`), else
    /// the defaults (OpenAI, gpt-4o-mini); 30 s timeout, 2 retries.
    pub fn new(base_url: Option<&str>, model: Option<&str>) -> ChatConfig {
        let given = |v: Option<&str>| v.map(str::trim).filter(|v| !v.is_empty()).map(String::from);
        ChatConfig {
            base_url: given(base_url)
                .or_else(|| env(BASE_URL_ENV))
                .unwrap_or_else(|| DEFAULT_BASE_URL.into()),
            model: given(model)
                .or_else(|| env(MODEL_ENV))
                .unwrap_or_else(|| DEFAULT_MODEL.into()),
            api_key: env(API_KEY_ENV).or_else(|| env("OPENAI_API_KEY")),
            timeout: Duration::from_secs(30),
            max_retries: 2,
        }
    }

    /// From the environment and defaults.
    pub fn from_env() -> ChatConfig {
        Self::new(None, None)
    }

    /// The request URL.
    pub fn url(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }

    /// Whether the API key may travel to `base_url`: over https, or in plain http only to
    /// this host (`localhost`, 127.0.0.0/8, `[::1]`), where nobody on the network reads it.
    pub fn key_may_be_sent(&self) -> bool {
        let url = self.base_url.trim();
        if url
            .get(..8)
            .is_some_and(|p| p.eq_ignore_ascii_case("https://"))
        {
            return true;
        }
        let Some(rest) = url
            .get(..7)
            .filter(|p| p.eq_ignore_ascii_case("http://"))
            .map(|_| &url[7..])
        else {
            return false;
        };
        let authority = rest.split(['/', '?', '#']).next().unwrap_or("");
        let host = authority.rsplit_once('@').map_or(authority, |(_, h)| h);
        let host = match host.strip_prefix('[') {
            Some(v6) => v6.split(']').next().unwrap_or(""),
            None => host.split(':').next().unwrap_or(""),
        };
        host.eq_ignore_ascii_case("localhost")
            || host
                .parse::<std::net::IpAddr>()
                .is_ok_and(|ip| ip.is_loopback())
    }
}

/// The chat-completions refiner, falling back to the embedded one.
pub struct ChatRefiner {
    config: ChatConfig,
    agent: ureq::Agent,
    fallback: Option<EmbeddedRefiner>,
}

impl std::fmt::Debug for ChatRefiner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChatRefiner")
            .field("config", &self.config)
            .field("fallback", &self.fallback.is_some())
            .finish_non_exhaustive()
    }
}

impl ChatRefiner {
    /// A client for `config`; `fallback` answers when the server cannot (without one,
    /// such failures are errors).
    pub fn new(config: ChatConfig, fallback: Option<EmbeddedRefiner>) -> ChatRefiner {
        // ring: rustls's other provider (aws-lc-rs) builds a large C library; ring's
        // provider is deprecated only for lacking post-quantum key exchange.
        #[allow(deprecated)]
        let provider = rustls::crypto::ring::default_provider();
        let tls = ureq::tls::TlsConfig::builder()
            .unversioned_rustls_crypto_provider(Arc::new(provider))
            .build();
        let agent = ureq::Agent::new_with_config(
            ureq::Agent::config_builder()
                .timeout_global(Some(config.timeout))
                .http_status_as_error(false)
                .tls_config(tls)
                .build(),
        );
        ChatRefiner {
            config,
            agent,
            fallback,
        }
    }

    /// The settings.
    pub fn config(&self) -> &ChatConfig {
        &self.config
    }

    /// The request body for one refinement.
    pub fn request_body(
        &self,
        current_prompt: Option<&str>,
        command: &str,
        history: &[String],
    ) -> Value {
        let user = json!({
            "current_prompt": current_prompt,
            "motion_history": history,
            "command": command,
        });
        json!({
            "model": self.config.model,
            "messages": [
                {"role": "system", "content": SYSTEM_PROMPT},
                {"role": "user", "content": user.to_string()},
            ],
            "temperature": 0,
        })
    }

    /// One request, no retry, no fallback.
    pub fn ask(
        &self,
        current_prompt: Option<&str>,
        command: &str,
        history: &[String],
    ) -> Result<Refinement, RefineError> {
        let body = self
            .request_body(current_prompt, command, history)
            .to_string();
        let mut req = self
            .agent
            .post(self.config.url())
            .header("Content-Type", "application/json");
        if let Some(k) = &self.config.api_key {
            if !self.config.key_may_be_sent() {
                return Err(RefineError::Chat(format!(
                    "refusing to send the API key to {} in plain http: use https, or a server on this host",
                    self.config.base_url
                )));
            }
            req = req.header("Authorization", format!("Bearer {k}"));
        }
        let resp = req
            .send(body.as_bytes())
            .map_err(|e| RefineError::Chat(format!("{}: {e}", self.config.url())))?;
        let status = resp.status().as_u16();
        let text = resp
            .into_body()
            .read_to_string()
            .map_err(|e| RefineError::Chat(format!("reading the answer: {e}")))?;
        if status != 200 {
            let snippet: String = text.chars().take(300).collect();
            return Err(RefineError::Chat(format!("HTTP {status}: {snippet}")));
        }
        let v: Value = serde_json::from_str(&text)
            .map_err(|e| RefineError::Chat(format!("the response is not JSON: {e}")))?;
        let content = v
            .pointer("/choices/0/message/content")
            .and_then(Value::as_str)
            .ok_or_else(|| {
                RefineError::Chat("no choices[0].message.content in the response".into())
            })?;
        let mut r = parse_answer(content, history)?;
        r.backend = "openai".into();
        Ok(r)
    }
}

/// The JSON object in a model's answer: the whole text, a ```json fenced block, or the
/// outermost `{…}`.
pub fn extract_json(content: &str) -> Option<&str> {
    let t = content.trim();
    if t.starts_with('{') && t.ends_with('}') {
        return Some(t);
    }
    if let Some(start) = t.find("```") {
        let rest = &t[start + 3..];
        let rest = rest
            .strip_prefix("json")
            .or_else(|| rest.strip_prefix("JSON"))
            .unwrap_or(rest);
        if let Some(end) = rest.find("```") {
            let inner = rest[..end].trim();
            if inner.starts_with('{') {
                return Some(inner);
            }
        }
    }
    let (a, b) = (t.find('{')?, t.rfind('}')?);
    (a < b).then(|| &t[a..=b])
}

/// Parses and validates a model's answer against `history`: a non-empty string
/// `prompt`; `closest_prompt_in_history` null or one of `history` (compared trimmed and
/// case-insensitively, returned as the history spells it); `motion_history` an array of
/// strings. The returned `motion_history` is `history` plus the prompt.
pub fn parse_answer(content: &str, history: &[String]) -> Result<Refinement, RefineError> {
    let bad = |why: String| RefineError::Chat(format!("unusable answer: {why}: {content:.200}"));
    let json = extract_json(content).ok_or_else(|| bad("no JSON object".into()))?;
    let v: Value = serde_json::from_str(json).map_err(|e| bad(format!("malformed JSON ({e})")))?;
    let o = v.as_object().ok_or_else(|| bad("not an object".into()))?;
    let prompt = match o.get("prompt") {
        Some(Value::String(s)) if !s.trim().is_empty() => s.trim().to_string(),
        Some(Value::String(_)) => return Err(bad("empty prompt".into())),
        Some(_) => return Err(bad("prompt is not a string".into())),
        None => return Err(bad("no prompt".into())),
    };
    let closest = match o.get("closest_prompt_in_history") {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) if s.trim().is_empty() => None,
        Some(Value::String(s)) => {
            let norm = |x: &str| x.trim().to_lowercase();
            match history.iter().find(|h| norm(h) == norm(s)) {
                Some(h) => Some(h.clone()),
                None => {
                    return Err(bad(format!(
                        "closest prompt {s:?} is not in the motion history"
                    )));
                }
            }
        }
        Some(_) => {
            return Err(bad(
                "closest_prompt_in_history is neither a string nor null".into(),
            ));
        }
    };
    match o.get("motion_history") {
        Some(Value::Array(a)) if a.iter().all(Value::is_string) => {}
        Some(_) => return Err(bad("motion_history is not a list of strings".into())),
        None => return Err(bad("no motion_history".into())),
    }
    Ok(Refinement {
        motion_history: history_with(history, &prompt),
        closest_prompt_in_history: closest,
        prompt,
        backend: String::new(),
    })
}

impl Refiner for ChatRefiner {
    fn refine(
        &mut self,
        current_prompt: Option<&str>,
        command: &str,
        history: &[String],
    ) -> Result<Refinement, RefineError> {
        let command = check_command(command)?;
        let attempts = 1 + self.config.max_retries;
        let mut last = None;
        for attempt in 1..=attempts {
            match self.ask(current_prompt, command, history) {
                Ok(r) => return Ok(r),
                Err(e) => {
                    tracing::warn!(attempt, attempts, "chat backend: {e}");
                    last = Some(e);
                }
            }
        }
        let err = last.expect("at least one attempt");
        match &mut self.fallback {
            Some(f) => {
                tracing::warn!(
                    "chat backend failed {attempts} times; the embedded refiner answers"
                );
                let mut r = f.refine(current_prompt, command, history)?;
                r.backend = format!("embedded (fallback: {err})");
                Ok(r)
            }
            None => Err(err),
        }
    }

    fn name(&self) -> &str {
        "openai"
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_api_key_goes_only_over_https_or_to_this_host() {
        let may = |url: &str| super::ChatConfig::new(Some(url), Some("m")).key_may_be_sent();
        for ok in [
            "https://example.org/v1",
            "HTTPS://example.org",
            "http://localhost:11434/v1",
            "http://127.0.0.1:8080/v1",
            "http://127.9.9.9/v1",
            "http://[::1]:8000/v1",
            "http://user@localhost/v1",
        ] {
            assert!(may(ok), "{ok}");
        }
        for bad in [
            "http://example.org/v1",
            "http://10.0.0.5:8000/v1",
            "http://localhost.example.org/v1",
            "http://127.0.0.1.example.org/v1",
            "http://[2001:db8::1]/v1",
            "ftp://localhost/v1",
            "localhost:8000",
        ] {
            assert!(!may(bad), "{bad}");
        }
    }

    use super::*;

    #[test]
    fn answers_are_validated() {
        let h = vec![
            "walk forward".to_string(),
            "stand still and raise your right hand".to_string(),
        ];
        let good = r#"{"prompt": "a person walks forward slowly", "closest_prompt_in_history": "walk forward", "motion_history": ["walk forward", "a person walks forward slowly"]}"#;
        let r = parse_answer(good, &h).unwrap();
        assert_eq!(r.closest_prompt_in_history.as_deref(), Some("walk forward"));
        assert_eq!(r.motion_history.len(), 3);
        let fenced = format!("Here you go:\n```json\n{good}\n```\n");
        assert_eq!(
            parse_answer(&fenced, &h).unwrap().prompt,
            "a person walks forward slowly"
        );
        let case = good.replace("\"walk forward\",", "\"Walk Forward \",");
        assert_eq!(
            parse_answer(&case, &h)
                .unwrap()
                .closest_prompt_in_history
                .as_deref(),
            Some("walk forward")
        );
        for bad in [
            r#"{"prompt": "", "closest_prompt_in_history": null, "motion_history": []}"#,
            r#"{"prompt": 3, "closest_prompt_in_history": null, "motion_history": []}"#,
            r#"{"prompt": "jump", "closest_prompt_in_history": "hop forward", "motion_history": []}"#,
            r#"{"prompt": "jump", "closest_prompt_in_history": 1, "motion_history": []}"#,
            r#"{"prompt": "jump", "closest_prompt_in_history": null, "motion_history": "x"}"#,
            r#"{"prompt": "jump", "closest_prompt_in_history": null}"#,
            r#"{"prompt": "jump", "closest_prompt_in_history": null, "motion_history": [}"#,
            "no json here",
        ] {
            assert!(parse_answer(bad, &h).is_err(), "{bad}");
        }
        let r = parse_answer(
            r#"{"prompt": "a person jumps", "closest_prompt_in_history": null, "motion_history": []}"#,
            &h,
        )
        .unwrap();
        assert_eq!(r.closest_prompt_in_history, None);
    }
}
